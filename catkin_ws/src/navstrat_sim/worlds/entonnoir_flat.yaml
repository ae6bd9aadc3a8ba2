# The tutorial's field with the U drawn the simple way: two thick segments
# with flat ends and a box. Kept beside the default (entonnoir.yaml, whose U
# follows the original bitmap's outlines) so the two can be compared.
# World units (the original's pixels); x right, y up (REP-103).
name: entonnoir_flat
field: {width: 600, height: 600}
walls:
  # borders (inner faces x=3, x=594, y=4, y=595)
  - {box: [0, 0, 3, 600]}
  - {box: [594, 0, 600, 600]}
  - {box: [0, 0, 600, 4]}
  - {box: [0, 595, 600, 600]}
  # the U: two arms as thick segments with flat ends (centre lines), their
  # lower ends buried in the bottom bar
  - {segment: [143, 161, 240, 297], thickness: 12}
  - {segment: [450, 160, 362, 297], thickness: 12}
  - {box: [229, 291, 372, 302]}
goal: {x: 300, y: 480, radius: 30}
start: {x: 300, y: 40}
