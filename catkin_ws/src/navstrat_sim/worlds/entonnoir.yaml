# The tutorial's field as the original practical draws it: a 600 x 600
# square with a U-shaped trap ("entonnoir", a funnel open toward the start),
# its walls pixels of 1 unit (pixel_size), as fastsim's bitmap has them: the
# arms' long edges are staircases. World units (the original's pixels); x
# right, y up (REP-103), rows of the original bitmap not flipped, so its
# numbers (start, goal) carry over unchanged.
#
# Our drawing, measured on the original bitmap (the practical's
# entonnoir2.pbm, not part of this project): each wall below becomes the
# pixels whose centres it covers. The borders have the bitmap's steps (its
# 1-pixel dithered stretches drawn solid: no robot fits through their
# holes); the U's arms and bar are convex polygons whose edges run through
# the middle of the bitmap's staircases. entonnoir_smooth.yaml is the same
# field with smooth walls, entonnoir_flat.yaml with flat-ended arms.
name: entonnoir
field: {width: 600, height: 600}
pixel_size: 1
walls:
  # borders (inner faces: x = 4 below y = 119, then x = 3; x = 594 below
  # y = 117, x = 595 below y = 417, then x = 596; y = 4; y = 595)
  - {box: [0, 0, 600, 4]}
  - {box: [0, 595, 600, 600]}
  - {box: [0, 0, 3, 600]}
  - {box: [3, 0, 4, 119]}
  - {box: [596, 0, 600, 600]}
  - {box: [595, 0, 596, 417]}
  - {box: [594, 0, 595, 117]}
  # left arm
  - polygon: [[242, 288], [243.5, 292.5], [228.25, 290.5], [221, 281], [206, 261], [151, 187],
              [138.5, 169.75], [138, 168], [138, 164], [140, 161], [146, 161], [149, 164], [152.25, 168.25],
              [173.5, 196.5], [225.25, 265.5], [240, 285.25]]
  # right arm
  - polygon: [[453, 160], [456, 162], [456, 167], [455, 170.5], [433.25, 203], [388.25, 270], [377.25, 286],
              [374.5, 289.5], [361, 289.5], [361.5, 288.5], [365, 283], [382.5, 256.5], [433.25, 180.75],
              [444, 165], [449, 160]]
  # bottom bar
  - polygon: [[229, 291.25], [374.5, 290], [375, 290], [370, 298], [367, 302], [364, 303], [360, 303],
              [240, 302], [237, 301], [234.5, 298.5], [230.5, 294], [229, 291.5]]
goal: {x: 300, y: 480, radius: 30}
start: {x: 300, y: 40}
