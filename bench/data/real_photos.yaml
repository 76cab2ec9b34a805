# Hand-drawn floor masks for real indoor photographs that ship in packages (nobody here
# made the photos; the polygons are ours, drawn on a 50-px grid overlay of each image and
# checked by eye at 1.5x zoom, so borders are good to a few pixels). The images are NOT
# copied: bench/real_photos.py reads them where their packages install them.
#
#   floor:   polygons (x, y in pixels of the original image) whose union is floor
#   exclude: polygons inside them that are not floor (people, furniture, objects)
#   circles: (x, y, r) discs that are not floor
#   lines:   (x0, y0, x1, y1, width) strokes that are not floor
#
# stuff.jpg is a tabletop seen from above: a "floor" of wood-grain laminate with objects on
# it (no horizon, no wall), the case of a uniform surface with small obstacles.
photos:
  - name: basketball1
    source: debian opencv-doc
    path: /usr/share/doc/opencv-doc/examples/data/basketball1.png
    floor:
      - [[0, 300], [42, 300], [42, 370], [200, 370], [200, 399], [447, 430], [466, 432], [466, 480], [0, 480]]
    exclude:
      - [[42, 300], [150, 300], [152, 440], [158, 480], [42, 480]]
  - name: basketball2
    source: debian opencv-doc
    path: /usr/share/doc/opencv-doc/examples/data/basketball2.png
    floor:
      - [[0, 300], [42, 300], [42, 370], [200, 370], [200, 399], [447, 430], [466, 432], [466, 480], [0, 480]]
    exclude:
      - [[42, 300], [150, 300], [152, 440], [158, 480], [42, 480]]
  - name: motorcycle_left
    source: pypi scikit-image (skimage.data)
    path: skimage:motorcycle_left.png
    floor:
      - [[0, 255], [50, 260], [120, 280], [330, 292], [520, 288], [741, 300], [741, 500], [0, 500]]
    exclude:
      - [[95, 200], [140, 170], [500, 150], [560, 160], [610, 265], [660, 320], [690, 400],
         [660, 450], [590, 455], [520, 420], [470, 360], [350, 375], [345, 435], [318, 435],
         [320, 380], [260, 385], [200, 405], [150, 395], [120, 350], [115, 280], [95, 230]]
  - name: stuff
    source: debian opencv-doc
    path: /usr/share/doc/opencv-doc/examples/data/stuff.jpg
    floor:
      - [[0, 0], [640, 0], [640, 480], [0, 480]]
    exclude:
      - [[314, 312], [354, 312], [354, 462], [314, 462]]
    circles:
      - [229, 58, 38]
      - [398, 187, 61]
      - [208, 308, 20]
    lines:
      - [60, 95, 338, 252, 11]
