// A ROS-free source that includes ROS: the layout check must reject it.
#include <ros/time.h>
