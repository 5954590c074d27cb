# Catalog of the substation enclosure classes: class name -> nominal outer dimensions [x, y, z] in metres.
# Box frame (origin at the centre): x = width of the front face, y = depth (front to back), z = height.
# All three dimensions of a class differ, so every face of a box can be told from the others.
classes:
  cabinet_large: {dimensions: [0.80, 0.60, 2.00]}  # floor-standing control / relay cabinet
  switchgear:    {dimensions: [1.00, 0.90, 2.20]}  # medium-voltage switchgear panel
  cabinet_small: {dimensions: [0.60, 0.40, 1.20]}  # marshalling / terminal cabinet
  junction_box:  {dimensions: [0.40, 0.20, 0.50]}  # wall-mounted junction box
  white_box:     {dimensions: [0.32, 0.26, 0.22]}  # small white instrument enclosure
