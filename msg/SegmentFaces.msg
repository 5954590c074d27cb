uint16 id
string class_name
float32 score
bool touches_border
uint32 n_points                    # points of the segment
FacePlane[] planes                 # 0-3 mutually near-orthogonal faces, largest first
string status                      # "" when usable; else why there is no plane
