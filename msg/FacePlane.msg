# One plane (a visible face) of a segment: normal . p + offset = 0 in the camera frame, normal towards
# the camera (offset > 0).
geometry_msgs/Vector3 normal
float64 offset
geometry_msgs/Point centroid       # weighted centroid of the inliers, on the plane
uint32[] inlier_indices            # organized indices (v * width + u) of the inliers, ascending
float32 rms_residual               # RMS point-to-plane distance of the inliers (m)
float32 inlier_ratio               # inliers / segment points
