# The tutorial's field with smooth walls: a 600 x 600 square with a U-shaped
# trap ("entonnoir", a funnel open toward the start). World units (the
# original's pixels); x right, y up (REP-103), rows of the original bitmap not
# flipped, so its numbers (start, goal) carry over unchanged. Kept beside the
# default (entonnoir.yaml, whose walls are pixels as the original's) so the
# two can be compared.
#
# The U's arms and bar are the convex outlines of the original bitmap's
# walls, measured on its pixel squares: each arm's lower tip is cut by a
# horizontal and a vertical edge, as the bitmap draws it (entonnoir_flat.yaml
# ends the arms with flat faces instead). Vertices in order; the diagonal
# edges run over the corners of the bitmap's pixel staircase.
name: entonnoir_smooth
field: {width: 600, height: 600}
walls:
  # borders (inner faces x=3, x=594, y=4, y=595)
  - {box: [0, 0, 3, 600]}
  - {box: [594, 0, 600, 600]}
  - {box: [0, 0, 600, 4]}
  - {box: [0, 595, 600, 600]}
  # left arm
  - polygon: [[242, 288], [242, 289], [227, 289], [223, 285], [202, 257], [152, 190], [139, 172], [138, 170],
              [138, 163], [140, 161], [147, 161], [149, 163], [156, 172], [177, 200], [227, 267], [240, 285]]
  # right arm
  - polygon: [[454, 160], [456, 162], [456, 169], [454, 173], [437, 199], [388, 272], [377, 288], [376, 289],
              [361, 289], [361, 288], [364, 283], [381, 257], [430, 184], [445, 162], [447, 160]]
  # bottom bar
  - polygon: [[227, 289], [375, 289], [375, 290], [372, 296], [368, 301], [366, 303], [300, 303], [238, 302],
              [236, 301], [234, 299], [230, 294], [227, 290]]
goal: {x: 300, y: 480, radius: 30}
start: {x: 300, y: 40}
