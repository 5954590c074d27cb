# One plane (a visible face) of a segment: n . p + d = 0 in the camera frame, n towards the camera.
float32[4] coefficients            # [nx, ny, nz, d]
uint32[] inlier_indices            # organized indices of the inliers
float32 rms_residual               # RMS point-to-plane distance of the inliers (m)
float32 inlier_ratio               # inliers / segment points
