uint16 id
string class_name
float32 score
bool touches_border
uint32 n_points
FaceRectangle[] rectangles         # one per face plane, same order
string status
