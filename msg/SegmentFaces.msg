# The faces of one segment, as PlaneSegmentation found them.
uint16 id
string class_name
float32 score
bool[4] touches_border             # mask reaches the image border: left, top, right, bottom
uint32 n_points                    # points of the segment
FacePlane[] planes                 # 0-3 mutually near-orthogonal faces, the dominant one first
string status                      # "" when usable; else why there is no plane
