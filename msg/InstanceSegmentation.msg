# The detector's output for one camera frame: a label image and the detections in it.
std_msgs/Header header             # stamp and frame of the image (= the cloud's)
sensor_msgs/Image labels           # mono8 or mono16, same size as the cloud; 0 = background, k = Detection.id
Detection[] detections
