# Who is in the picture, counted by eye, for benchmarks/eval_people.py (issue 27): the 20
# COCO photos of ../shared/data/media/coco_people and every 20th frame (0, 20, ..., 200) of
# videos/street_multi_person.avi. No data is copied here: file names, frame numbers and
# rough positions only.
#
# How it was made: labelled by the "labels" helper of issue 27 (an engineer of the session,
# by eye, on 2026-12-24), looking at each photo and frame with a 10% grid drawn over it,
# then at zoomed crops with a 5% grid for the crowded parts (257, 357, 395, 488, 544 and
# every street frame), then a second time with these boxes drawn over the images. Nobody
# ran a detector to make or check them.
#
# What counts: a person whose upper body is visible: the head and shoulders, and at least
# one arm's shoulder and elbow (a back view counts). Each gets a box [x0, y0, x1, y1] as
# fractions of the image's width and height (y down) around the whole visible person.
# The boxes are ROUGH: a few hundredths off is usual, more on blurred people.
#   partial: true  the upper body is cut by the frame or mostly hidden behind someone or
#                  something (it is still a person: finding it is not a false person).
#   tiny           is not written here: eval_people.py derives it from the box (height
#                  < 0.10 of the image).
# Partial and tiny people are reported apart, not in the main recall.
#   crowd          regions of a distant crowd that were not counted one by one (stadium
#                  stands, the far side of the street): a found person not matching a
#                  label whose box centre lies in one is neither counted nor false (as
#                  COCO's crowd regions). In the street frames the far pavement's people
#                  whose upper body is clear are still labelled one by one inside it.
# Not counted at all: people of whom only legs or feet are in the picture, faces on
# posters and screens, a teddy bear.
# `what` says who is meant; `doubt` says where another labeller could count otherwise.
photos:
  coco_people/COCO_val2014_000000000192.jpg:  # baseball, home plate at night
    people:
      - {box: [0.42, 0.38, 0.59, 0.87], what: "batter in a blue helmet walking"}
      - {box: [0.55, 0.53, 0.75, 1.00], what: "umpire in black, back to the camera, cut at the bottom"}
      - box: [0.69, 0.46, 0.80, 0.95]
        what: catcher in a red helmet standing, his left side behind the umpire
        doubt: a third of his body is hidden behind the umpire; counted as whole
      - {box: [0.00, 0.56, 0.06, 1.00], partial: true, what: "player cut by the left edge"}
  coco_people/COCO_val2014_000000000241.jpg:  # living room, video game
    people:
      - {box: [0.30, 0.01, 0.69, 0.98], what: "standing man in a checked shirt"}
      - {box: [0.00, 0.40, 0.43, 0.96], what: "seated man on the left"}
      - {box: [0.61, 0.41, 0.85, 0.83], what: "woman on the sofa holding a red cushion"}
    doubt: legs of two more people at the right edge and bottom right; no upper body, not counted
  coco_people/COCO_val2014_000000000257.jpg:  # plaza with food trucks: crowded
    people:
      - {box: [0.23, 0.71, 0.33, 1.00], what: "man pushing a pram, backpack"}
      - box: [0.12, 0.68, 0.15, 0.78]
        what: woman in white by the bollards
        doubt: box height about 0.10, on the tiny border
      - {box: [0.035, 0.75, 0.06, 1.00], partial: true, what: "person behind the sign at the left edge"}
      - box: [0.29, 0.69, 0.34, 0.83]
        what: man in green behind the pram man
        doubt: his lower half is behind the backpack
      - {box: [0.345, 0.70, 0.375, 0.83], what: "woman in grey"}
      - {box: [0.365, 0.685, 0.395, 0.82], what: "man with a blue cap and pink shirt"}
      - {box: [0.39, 0.69, 0.43, 0.84], what: "man in a black shirt and shorts"}
      - {box: [0.425, 0.70, 0.46, 0.83], what: "woman in grey with blue shorts"}
      - {box: [0.47, 0.71, 0.51, 0.85], what: "woman in a red top"}
      - {box: [0.50, 0.70, 0.54, 0.85], what: "man in black with khaki trousers"}
      # Small people at the trucks and across the road (tiny: under 0.10 high).
      - {box: [0.20, 0.685, 0.23, 0.755], what: "woman in red at the truck"}
      - {box: [0.185, 0.69, 0.20, 0.75], partial: true, what: "person in camouflage at the truck"}
      - {box: [0.33, 0.68, 0.36, 0.74], what: "person in teal"}
      - {box: [0.26, 0.68, 0.28, 0.72], partial: true, what: "person in black at the truck"}
      - {box: [0.43, 0.65, 0.45, 0.69], partial: true, what: "vendor inside the truck"}
      - {box: [0.14, 0.68, 0.155, 0.72], partial: true, what: "person behind the woman in white"}
      - {box: [0.66, 0.69, 0.68, 0.75], what: "person across the road"}
      - {box: [0.70, 0.70, 0.72, 0.77], what: "person across the road"}
      - {box: [0.735, 0.70, 0.755, 0.76], what: "person across the road"}
      - {box: [0.81, 0.70, 0.83, 0.77], what: "person at the far truck"}
      - {box: [0.83, 0.70, 0.85, 0.77], what: "person at the far truck"}
      - {box: [0.845, 0.70, 0.865, 0.77], what: "person at the far truck"}
      - {box: [0.86, 0.70, 0.88, 0.77], what: "person at the far truck"}
      - {box: [0.895, 0.70, 0.915, 0.77], what: "person at the far truck"}
      - {box: [0.91, 0.70, 0.93, 0.76], what: "person at the far truck"}
    doubt: the far groups overlap; their count (9 across the road) may be off by two
  coco_people/COCO_val2014_000000000294.jpg:  # kitchen
    people:
      - {box: [0.04, 0.16, 0.62, 1.00], what: "man reaching for the pans"}
  coco_people/COCO_val2014_000000000328.jpg:  # three cadets on a bench
    people:
      - {box: [0.07, 0.14, 0.42, 0.85], what: "left cadet behind his cap"}
      - {box: [0.31, 0.19, 0.63, 0.93], what: "middle cadet reading"}
      - {box: [0.53, 0.13, 0.92, 1.00], what: "right cadet in a peaked cap"}
  coco_people/COCO_val2014_000000000338.jpg:  # wide kitchen
    people:
      - {box: [0.51, 0.43, 0.66, 1.00], what: "man in a white cap writing"}
      - {box: [0.69, 0.53, 0.78, 0.99], what: "woman at the door"}
  coco_people/COCO_val2014_000000000357.jpg:  # baseball field from high up (640x218 px)
    people:
      - {box: [0.11, 0.37, 0.15, 0.59], what: "pitcher"}
      - {box: [0.31, 0.11, 0.36, 0.25], what: "runner at first base"}
      - {box: [0.39, 0.04, 0.43, 0.15], what: "base umpire"}
      - {box: [0.41, 0.08, 0.47, 0.25], what: "first baseman"}
      - {box: [0.53, 0.10, 0.57, 0.26], what: "fielder"}
      - {box: [0.83, 0.55, 0.87, 0.86], what: "batter"}
      - {box: [0.89, 0.73, 0.93, 0.90], what: "catcher crouching"}
      - {box: [0.92, 0.70, 0.97, 0.93], what: "home-plate umpire"}
    crowd: [[0.69, 0.00, 1.00, 0.30]]  # spectators in the stands
    doubt: every player is only 25-70 pixels tall; above 0.10 of this flat image, so not tiny
  coco_people/COCO_val2014_000000000360.jpg:  # snowboard jump
    people:
      - box: [0.48, 0.37, 0.62, 0.52]
        what: snowboarder in the air
        doubt: twisted sideways with the board across; head, shoulders and one arm show
      - box: [0.20, 0.73, 0.26, 0.79]
        partial: true
        what: heads behind the snow bank
        doubt: one or two people; only dark heads show
  coco_people/COCO_val2014_000000000395.jpg:  # man on the phone, crowded street behind
    people:
      - {box: [0.19, 0.25, 0.86, 1.00], what: "old man in an orange jacket on the phone"}
      - {box: [0.00, 0.37, 0.10, 0.84], what: "blurred man in a black jacket on the left"}
      - {box: [0.12, 0.47, 0.24, 0.83], what: "blurred boy in a striped shirt"}
      - {box: [0.86, 0.38, 0.99, 1.00], what: "blurred man in a cap holding a cup"}
      - {box: [0.71, 0.44, 0.79, 0.60], partial: true, what: "blonde woman behind the old man's shoulder"}
      - {box: [0.79, 0.40, 0.88, 0.80], partial: true, what: "man in grey behind the man with the cup"}
      - {box: [0.25, 0.55, 0.30, 0.68], partial: true, what: "person in teal behind the old man"}
      - {box: [0.00, 0.55, 0.03, 0.75], partial: true, what: "person cut by the left edge"}
    crowd: [[0.00, 0.28, 1.00, 0.46]]  # the blurred crowd's heads further back
    doubt: the background is out of focus; the three blurred people counted whole could be called partial
  coco_people/COCO_val2014_000000000415.jpg:  # tennis serve
    people:
      - {box: [0.00, 0.40, 0.33, 0.87], what: "tennis player bending after a serve"}
  coco_people/COCO_val2014_000000000428.jpg:  # baby and cake
    people:
      - {box: [0.36, 0.07, 0.91, 1.00], what: "baby with cake on the face"}
  coco_people/COCO_val2014_000000000459.jpg:  # mirror photo
    people:
      - {box: [0.00, 0.12, 0.98, 1.00], what: "man in a suit holding a camera (a mirror picture; one person)"}
  coco_people/COCO_val2014_000000000474.jpg:  # boy catching
    people:
      - {box: [0.26, 0.09, 0.99, 0.93], what: "boy with a baseball glove"}
  coco_people/COCO_val2014_000000000488.jpg:  # college baseball
    people:
      - {box: [0.06, 0.52, 0.20, 0.87], what: "umpire"}
      - {box: [0.17, 0.60, 0.37, 0.87], what: "catcher"}
      - {box: [0.29, 0.52, 0.44, 0.84], what: "batter"}
      - box: [0.33, 0.49, 0.37, 0.66]
        what: player standing behind the batter
        doubt: his legs are behind the batter; upper body clear
      - {box: [0.85, 0.53, 0.92, 0.65], what: "fielder on the right"}
      - {box: [0.335, 0.44, 0.345, 0.47], what: "person on the far hill"}
      - {box: [0.345, 0.44, 0.36, 0.47], what: "person on the far hill"}
  coco_people/COCO_val2014_000000000536.jpg:  # three women in dresses
    people:
      - {box: [0.20, 0.20, 0.42, 1.00], what: "woman on the left with a phone"}
      - {box: [0.40, 0.24, 0.61, 1.00], what: "woman in the middle with a phone"}
      - {box: [0.67, 0.39, 0.99, 1.00], what: "blonde woman seated on the right"}
  coco_people/COCO_val2014_000000000544.jpg:  # pro baseball, full stands
    people:
      - {box: [0.04, 0.63, 0.20, 0.97], what: "umpire"}
      - {box: [0.17, 0.70, 0.35, 0.96], what: "catcher"}
      - {box: [0.40, 0.56, 0.57, 0.95], what: "batter"}
      - {box: [0.00, 0.51, 0.05, 0.70], what: "man in a cap standing in the dugout, at the left edge"}
      - {box: [0.04, 0.55, 0.10, 0.70], what: "man seated in the dugout"}
      - {box: [0.03, 0.46, 0.065, 0.55], what: "man in a cap behind the dugout"}
      - {box: [0.12, 0.46, 0.16, 0.55], what: "man in green behind the wall"}
      - {box: [0.27, 0.50, 0.30, 0.55], what: "woman behind the wall"}
      - {box: [0.31, 0.50, 0.35, 0.55], what: "man in white behind the wall"}
      - {box: [0.23, 0.46, 0.28, 0.55], partial: true, what: "cameraman, face behind the camera"}
      - {box: [0.39, 0.46, 0.43, 0.55], partial: true, what: "cameraman, face behind the camera"}
    crowd: [[0.00, 0.00, 1.00, 0.46]]  # the stands
  coco_people/COCO_val2014_000000000564.jpg:  # indoor tennis
    people:
      - {box: [0.45, 0.52, 0.78, 0.95], what: "tennis player running (motion blur)"}
      - box: [0.83, 0.31, 1.00, 0.46]
        what: spectator in yellow in the seats
        doubt: cut by the right edge; head, shoulders and an arm show, so counted whole
  coco_people/COCO_val2014_000000000569.jpg:  # kites in a square
    people:
      - {box: [0.14, 0.55, 0.27, 0.86], what: "person flying kites, back to the camera"}
  coco_people/COCO_val2014_000000000589.jpg:  # night, swinging
    people:
      - {box: [0.55, 0.40, 0.77, 0.76], what: "man swinging in the dark"}
  coco_people/COCO_val2014_000000000623.jpg:  # girl and bear
    people:
      - {box: [0.44, 0.01, 0.90, 1.00], what: "woman hugging a giant teddy bear (the bear is not counted)"}
videos:
  # A hand-held camera on a Paris square: a couple hugging in front (one holds a cardboard
  # sign), people passing on the pavement on the left, a crowd on the far pavement. The
  # camera tilts, so everyone moves up and down between frames. Frame 0 is motion-blurred.
  # The far pavement's people are 0.12-0.20 of the frame high and overlap; the ones
  # whose head, shoulders and an arm stand apart are labelled, the others are in `crowd`.
  videos/street_multi_person.avi:
    every: 20
    frames:
      0:
        people:
          - {box: [0.46, 0.03, 0.56, 0.55], what: "purple-haired person in a denim jacket, hugging"}
          - {box: [0.44, 0.08, 0.50, 0.52], partial: true, what: "person in teal being hugged, face hidden"}
          - {box: [0.11, 0.07, 0.15, 0.36], what: "man in grey with a neon cap, back to the camera"}
          - {box: [0.15, 0.10, 0.19, 0.33], what: "person in a khaki jacket"}
          - {box: [0.195, 0.11, 0.25, 0.41], what: "woman in a black coat"}
          - {box: [0.27, 0.07, 0.33, 0.42], what: "man in a grey shirt with a white bag"}
          - {box: [0.40, 0.08, 0.45, 0.27], what: "man in a white shirt"}
          - {box: [0.76, 0.07, 0.80, 0.22], what: "far pavement, red top"}
          - {box: [0.81, 0.04, 0.85, 0.25], what: "far pavement, man in a dark jacket"}
          - {box: [0.85, 0.06, 0.88, 0.19], what: "far pavement, woman in white"}
          - {box: [0.90, 0.04, 0.93, 0.20], what: "far pavement, man in grey"}
          - {box: [0.93, 0.04, 0.97, 0.24], what: "far pavement, man in dark clothes"}
          - {box: [0.97, 0.05, 1.00, 0.25], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.00, 1.00, 0.32]]
        doubt: motion blur; the crowd between x 0.25 and 0.45 could hold three more upper bodies
      20:
        people:
          - {box: [0.50, 0.19, 0.60, 0.68], what: "purple-haired person, hugging"}
          - {box: [0.49, 0.24, 0.55, 0.66], partial: true, what: "person in teal being hugged"}
          - {box: [0.225, 0.25, 0.30, 0.55], what: "woman in a black coat"}
          - {box: [0.35, 0.20, 0.44, 0.54], what: "man in a grey shirt with a white bag"}
          - {box: [0.17, 0.20, 0.23, 0.49], what: "man in grey with a neon cap, at the lamp post"}
          - {box: [0.26, 0.24, 0.32, 0.45], partial: true, what: "person with a green bag behind the woman"}
          - {box: [0.455, 0.23, 0.49, 0.41], what: "man in a white shirt"}
          - {box: [0.75, 0.22, 0.78, 0.35], what: "far pavement, person in beige"}
          - {box: [0.82, 0.24, 0.85, 0.36], what: "far pavement, red top"}
          - {box: [0.84, 0.20, 0.88, 0.39], what: "far pavement, bald man in a dark jacket"}
          - {box: [0.92, 0.21, 0.95, 0.36], what: "far pavement, woman in dark clothes"}
          - {box: [0.97, 0.20, 1.00, 0.38], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.15, 1.00, 0.42]]
      40:
        people:
          - {box: [0.53, 0.16, 0.61, 0.67], what: "purple-haired person, hugging"}
          - {box: [0.50, 0.22, 0.56, 0.64], partial: true, what: "person in teal being hugged"}
          - {box: [0.205, 0.21, 0.27, 0.54], what: "woman in a black coat"}
          - {box: [0.26, 0.22, 0.31, 0.50], what: "woman with dark red hair"}
          - {box: [0.36, 0.17, 0.45, 0.52], what: "man in a grey shirt with a white bag"}
          - {box: [0.20, 0.17, 0.24, 0.45], partial: true, what: "man with the neon cap, behind the woman"}
          - {box: [0.28, 0.20, 0.32, 0.35], partial: true, what: "person with a white cap and green bag"}
          - {box: [0.32, 0.22, 0.35, 0.39], what: "man in dark clothes"}
          - {box: [0.455, 0.20, 0.49, 0.39], what: "man in a white shirt"}
          - {box: [0.76, 0.21, 0.79, 0.34], what: "far pavement, woman in beige"}
          - {box: [0.78, 0.21, 0.81, 0.34], what: "far pavement, walker in jeans"}
          - {box: [0.86, 0.19, 0.90, 0.38], what: "far pavement, bald man"}
          - {box: [0.89, 0.21, 0.92, 0.35], what: "far pavement, dark hair, red bag"}
          - {box: [0.92, 0.21, 0.95, 0.34], what: "far pavement, dark clothes"}
          - {box: [0.955, 0.21, 0.99, 0.34], what: "far pavement, white and orange"}
        crowd: [[0.00, 0.15, 1.00, 0.40]]
      60:
        people:
          - {box: [0.53, 0.23, 0.61, 0.73], what: "purple-haired person, hugging"}
          - {box: [0.50, 0.28, 0.56, 0.71], partial: true, what: "person in teal being hugged"}
          - {box: [0.19, 0.28, 0.25, 0.62], what: "woman in a black coat"}
          - {box: [0.25, 0.29, 0.31, 0.58], what: "woman with dark red hair"}
          - {box: [0.38, 0.24, 0.45, 0.59], what: "man in a grey shirt with a white bag"}
          - {box: [0.22, 0.24, 0.26, 0.40], partial: true, what: "bald man in grey behind the women"}
          - {box: [0.285, 0.28, 0.32, 0.45], partial: true, what: "person with a white cap and green bag"}
          - {box: [0.32, 0.29, 0.35, 0.45], what: "woman in a white top"}
          - {box: [0.455, 0.27, 0.49, 0.45], what: "man in a white shirt"}
          - {box: [0.76, 0.27, 0.79, 0.42], what: "far pavement, woman in beige"}
          - {box: [0.79, 0.27, 0.82, 0.40], what: "far pavement, walker in jeans"}
          - {box: [0.855, 0.24, 0.895, 0.44], what: "far pavement, bald man"}
          - {box: [0.895, 0.26, 0.92, 0.41], what: "far pavement, man in dark clothes"}
          - {box: [0.92, 0.26, 0.95, 0.41], what: "far pavement, woman in red"}
          - {box: [0.96, 0.26, 1.00, 0.42], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.22, 1.00, 0.46]]
      80:
        people:
          - {box: [0.50, 0.18, 0.60, 0.70], what: "purple-haired person, back to the camera"}
          - {box: [0.49, 0.25, 0.53, 0.68], partial: true, what: "person in teal being hugged"}
          - {box: [0.13, 0.26, 0.21, 0.63], what: "woman in a black coat, hand on her head"}
          - {box: [0.23, 0.26, 0.30, 0.56], what: "woman with dark red hair"}
          - {box: [0.38, 0.21, 0.46, 0.56], what: "man in a grey shirt with a white bag"}
          - {box: [0.21, 0.21, 0.25, 0.44], what: "bald man in grey"}
          - {box: [0.27, 0.25, 0.31, 0.44], partial: true, what: "person with a white cap and green bag"}
          - {box: [0.30, 0.26, 0.33, 0.43], what: "person in dark clothes and jeans"}
          - {box: [0.45, 0.24, 0.49, 0.42], what: "man in a white shirt"}
          - {box: [0.00, 0.30, 0.03, 0.55], partial: true, what: "person cut by the left edge"}
          - {box: [0.745, 0.22, 0.78, 0.35], what: "far pavement, woman in beige"}
          - {box: [0.77, 0.22, 0.80, 0.35], what: "far pavement, walker in jeans"}
          - {box: [0.835, 0.20, 0.875, 0.39], what: "far pavement, bald man"}
          - {box: [0.875, 0.22, 0.90, 0.38], what: "far pavement, man in beige trousers"}
          - {box: [0.90, 0.21, 0.935, 0.37], what: "far pavement, man with a red bag"}
          - {box: [0.935, 0.22, 0.97, 0.33], what: "far pavement, dark clothes"}
        crowd: [[0.00, 0.18, 1.00, 0.42]]
      100:
        people:
          - {box: [0.50, 0.17, 0.63, 0.70], what: "purple-haired person, back to the camera"}
          - {box: [0.49, 0.22, 0.55, 0.68], partial: true, what: "person in teal being hugged"}
          - {box: [0.10, 0.24, 0.18, 0.61], what: "woman in a black coat, hand on her head"}
          - {box: [0.25, 0.25, 0.32, 0.54], what: "woman with dark red hair and sunglasses"}
          - {box: [0.40, 0.18, 0.46, 0.55], what: "man in a grey shirt with a white bag"}
          - {box: [0.00, 0.18, 0.05, 0.55], partial: true, what: "man with a backpack cut by the left edge"}
          - {box: [0.235, 0.20, 0.27, 0.45], what: "bald man in grey"}
          - {box: [0.29, 0.25, 0.33, 0.44], partial: true, what: "person with a white cap and green bag"}
          - {box: [0.45, 0.26, 0.49, 0.42], what: "man in a white shirt"}
          - {box: [0.715, 0.23, 0.745, 0.36], what: "far pavement, woman in beige"}
          - {box: [0.745, 0.22, 0.78, 0.36], what: "far pavement, walker in jeans"}
          - {box: [0.85, 0.21, 0.89, 0.39], what: "far pavement, bald man"}
          - {box: [0.89, 0.22, 0.915, 0.38], what: "far pavement, man in beige trousers"}
          - {box: [0.935, 0.22, 0.965, 0.37], what: "far pavement, man with a red bag"}
          - {box: [0.965, 0.22, 1.00, 0.37], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.18, 1.00, 0.42]]
      120:
        people:
          - {box: [0.51, 0.25, 0.655, 0.83], what: "purple-haired person"}
          - box: [0.59, 0.29, 0.66, 0.80]
            partial: true
            what: person in teal with a painted face, behind the purple-haired one
            doubt: head and one arm show; most of the body is hidden
          - {box: [0.00, 0.22, 0.09, 0.62], what: "man in a blue jacket with a backpack"}
          - {box: [0.09, 0.31, 0.17, 0.71], what: "woman in a black coat"}
          - {box: [0.28, 0.31, 0.35, 0.62], what: "woman with dark red hair and sunglasses"}
          - {box: [0.43, 0.26, 0.49, 0.63], what: "man in a grey shirt with a white bag"}
          - {box: [0.27, 0.27, 0.31, 0.45], partial: true, what: "bald man in grey behind the women"}
          - {box: [0.33, 0.31, 0.37, 0.50], partial: true, what: "person with a white cap and green bag"}
          - {box: [0.00, 0.30, 0.03, 0.60], partial: true, what: "person cut by the left edge"}
          - {box: [0.655, 0.32, 0.685, 0.44], what: "far pavement, woman in pink shorts"}
          - {box: [0.75, 0.32, 0.78, 0.45], what: "far pavement, woman in beige"}
          - {box: [0.78, 0.31, 0.81, 0.45], what: "far pavement, walker in jeans"}
          - {box: [0.885, 0.30, 0.915, 0.49], what: "far pavement, bald man"}
          - {box: [0.93, 0.32, 0.96, 0.47], what: "far pavement, woman in red"}
          - {box: [0.96, 0.31, 0.99, 0.47], what: "far pavement, man in beige trousers"}
        crowd: [[0.00, 0.25, 1.00, 0.52]]
      140:
        people:
          - {box: [0.50, 0.17, 0.63, 0.81], what: "purple-haired person"}
          - {box: [0.58, 0.20, 0.68, 0.73], what: "person in teal with a painted face"}
          - {box: [0.00, 0.25, 0.11, 0.66], what: "woman in a black coat at the left edge"}
          - {box: [0.00, 0.17, 0.09, 0.45], partial: true, what: "man with a backpack behind her"}
          - {box: [0.25, 0.25, 0.33, 0.58], what: "woman with dark red hair and sunglasses"}
          - {box: [0.41, 0.20, 0.49, 0.57], what: "man in a grey shirt with a white bag"}
          - {box: [0.27, 0.21, 0.31, 0.40], partial: true, what: "bald man in grey behind the woman"}
          - {box: [0.32, 0.24, 0.36, 0.43], what: "woman in a white top"}
          - {box: [0.735, 0.24, 0.765, 0.38], what: "far pavement, woman in beige"}
          - {box: [0.76, 0.23, 0.79, 0.37], what: "far pavement, walker in jeans"}
          - {box: [0.83, 0.22, 0.86, 0.37], what: "far pavement, woman in a white dress"}
          - {box: [0.86, 0.21, 0.90, 0.41], what: "far pavement, bald man"}
          - {box: [0.90, 0.23, 0.93, 0.41], what: "far pavement, woman with grey hair"}
          - {box: [0.93, 0.22, 0.97, 0.41], what: "far pavement, man in beige trousers"}
          - {box: [0.97, 0.22, 1.00, 0.40], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.15, 1.00, 0.42]]
      160:
        people:
          - {box: [0.46, 0.17, 0.57, 0.84], what: "purple-haired person"}
          - {box: [0.555, 0.21, 0.64, 0.75], what: "person in teal with a painted face"}
          - {box: [0.00, 0.18, 0.07, 0.55], what: "man in a blue jacket with a backpack"}
          - {box: [0.175, 0.26, 0.27, 0.60], what: "woman with dark red hair and sunglasses"}
          - {box: [0.355, 0.22, 0.42, 0.58], what: "man in a grey shirt with a white bag"}
          - {box: [0.22, 0.21, 0.26, 0.45], partial: true, what: "bald man in grey behind the woman"}
          - {box: [0.26, 0.25, 0.30, 0.46], partial: true, what: "person in white with a green bag"}
          - {box: [0.30, 0.24, 0.34, 0.45], what: "person in dark clothes and jeans"}
          - {box: [0.41, 0.24, 0.45, 0.44], what: "woman behind the man in grey"}
          - {box: [0.675, 0.24, 0.70, 0.39], what: "far pavement, woman in beige"}
          - {box: [0.70, 0.23, 0.735, 0.39], what: "far pavement, walker in jeans"}
          - {box: [0.81, 0.22, 0.84, 0.40], what: "far pavement, bald man"}
          - {box: [0.85, 0.24, 0.88, 0.36], what: "far pavement, woman in a white dress"}
          - {box: [0.90, 0.23, 0.93, 0.40], what: "far pavement, woman with grey hair"}
          - {box: [0.93, 0.23, 0.96, 0.40], what: "far pavement, man in beige trousers"}
          - {box: [0.97, 0.22, 1.00, 0.40], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.15, 1.00, 0.42]]
      180:
        people:
          - {box: [0.48, 0.18, 0.70, 0.87], what: "purple-haired person walking"}
          - {box: [0.50, 0.25, 0.62, 0.76], partial: true, what: "person in teal behind the purple-haired one"}
          - {box: [0.00, 0.20, 0.08, 0.57], what: "man in a blue jacket with a backpack"}
          - {box: [0.18, 0.27, 0.27, 0.63], what: "woman with dark red hair and sunglasses"}
          - {box: [0.35, 0.21, 0.43, 0.61], what: "man in a grey shirt with a white bag"}
          - {box: [0.215, 0.24, 0.25, 0.46], partial: true, what: "bald man in grey behind the woman"}
          - {box: [0.255, 0.27, 0.28, 0.45], what: "person in a khaki jacket"}
          - {box: [0.28, 0.28, 0.31, 0.46], what: "person in a white top"}
          - {box: [0.42, 0.26, 0.45, 0.46], what: "woman behind the man in grey"}
          - {box: [0.455, 0.25, 0.495, 0.45], what: "man in a white shirt"}
          - {box: [0.675, 0.26, 0.70, 0.40], what: "far pavement, woman in beige"}
          - {box: [0.70, 0.25, 0.73, 0.40], what: "far pavement, walker in jeans"}
          - {box: [0.82, 0.23, 0.85, 0.41], what: "far pavement, bald man"}
          - {box: [0.86, 0.25, 0.89, 0.38], what: "far pavement, woman in a white dress"}
          - {box: [0.91, 0.25, 0.94, 0.41], what: "far pavement, woman with grey hair"}
          - {box: [0.94, 0.24, 0.97, 0.41], what: "far pavement, man in beige trousers"}
          - {box: [0.97, 0.24, 1.00, 0.40], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.18, 1.00, 0.45]]
      200:
        people:
          - {box: [0.66, 0.11, 0.85, 0.86], what: "purple-haired person walking right"}
          - {box: [0.49, 0.17, 0.61, 0.68], what: "person in teal with a painted face, an arm up"}
          - {box: [0.00, 0.14, 0.09, 0.50], what: "man in a blue jacket with a backpack"}
          - {box: [0.14, 0.20, 0.23, 0.59], what: "woman with dark red hair and sunglasses"}
          - {box: [0.33, 0.15, 0.42, 0.55], what: "man in a grey shirt with a white bag"}
          - {box: [0.21, 0.17, 0.245, 0.40], what: "bald man in grey, back to the camera"}
          - {box: [0.25, 0.20, 0.28, 0.39], what: "person in a khaki jacket"}
          - {box: [0.28, 0.20, 0.31, 0.39], what: "person in a white top"}
          - {box: [0.405, 0.20, 0.44, 0.40], what: "woman behind the man in grey"}
          - {box: [0.455, 0.18, 0.48, 0.40], what: "man in a white shirt"}
          - {box: [0.63, 0.20, 0.66, 0.31], what: "far pavement, woman in pink shorts"}
          - {box: [0.66, 0.20, 0.69, 0.34], partial: true, what: "far pavement, woman in beige behind the walker"}
          - {box: [0.815, 0.18, 0.85, 0.35], what: "far pavement, bald man"}
          - {box: [0.86, 0.19, 0.885, 0.33], what: "far pavement, woman in a white dress"}
          - {box: [0.90, 0.19, 0.93, 0.35], what: "far pavement, man in dark clothes"}
          - {box: [0.93, 0.20, 0.96, 0.35], what: "far pavement, woman with grey hair"}
          - {box: [0.96, 0.19, 1.00, 0.35], partial: true, what: "far pavement, cut by the right edge"}
        crowd: [[0.00, 0.12, 1.00, 0.40]]
