<?xml version="1.0"?>
<package format="2">
  <name>hydra_rt_ros</name>
  <version>0.1.0</version>
  <description>A ROS 1 node running a HYDRA policy on hydra-rt's live loop: camera, end-effector
    pose and gripper topics in, the command and each tick's event out.</description>
  <maintainer email="maintainers@users.noreply.hydrart.example">hydra-rt</maintainer>
  <license>Unspecified (that of the hydra-rt repository)</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>rospy</exec_depend>
</package>
