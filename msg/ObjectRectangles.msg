# The face rectangles of one segment (AxisSearch), one per face plane, in the same order.
uint16 id
string class_name
float32 score
bool[4] touches_border             # mask reaches the image border: left, top, right, bottom
uint32 n_points
FaceRectangle[] rectangles
string status                      # "" when usable; else why there is no rectangle
