# A robot's own recording (docs/recordings.md): a ROS 1 .bag, an .mcap file or a ROS 2 bag
# folder per sequence under the root, the clouds of one sensor_msgs/PointCloud2 topic with
# the odometry the robot recorded as the poses.
#   export ROSBAG_ROOT=/data/bags   (holds e.g. run_2024_05_01.bag, lab.mcap, ros2_bag/)
#   lidarpr dataset info configs/datasets/rosbag.yaml --sequence run_2024_05_01
dataset:
  format: rosbag
  root: ${ROSBAG_ROOT:-data/bags}
  # Your sensor's beam table (a preset or elevations_deg): projections need it.
  sensor: {model: vlp16}
  topics: {points: /velodyne_points, poses: /odom}
  # The LiDAR's pose in the odometry's child frame (base_link): x y z qx qy qz qw.
  rosbag: {sensor_to_base: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]}
# The recorded odometry is the robot's pose estimate as it is: no simulated drift on top.
loop:
  odometry: {translation_noise: 0.0, yaw_noise_deg_per_m: 0.0}
eval:
  regime: intra
  intra: {split_fraction: 0.75}
