# One detected instance, as a segmentation network reports it.
uint16 id                          # value of this instance's pixels in the label image (> 0)
string class_name                  # catalog class (or any class for unknown objects)
float32 score                      # detector confidence in [0, 1]
sensor_msgs/RegionOfInterest roi   # bounding box in the image (pixels)
