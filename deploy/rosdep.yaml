# rosdep keys of the packages' dependencies that rosdep's own lists do not have (they are on PyPI only).
# Use: echo "yaml file://$PWD/deploy/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-pneu.list
#      rosdep update && rosdep install --from-paths src --ignore-src -y
python3-rosbags-pip:
  ubuntu:
    pip:
      packages: [rosbags]
  debian:
    pip:
      packages: [rosbags]
python3-mcap-pip:
  ubuntu:
    pip:
      packages: [mcap]
  debian:
    pip:
      packages: [mcap]
python3-foxglove-sdk-pip:
  ubuntu:
    pip:
      packages: [foxglove-sdk]
  debian:
    pip:
      packages: [foxglove-sdk]
python3-dask-distributed-pip:
  ubuntu:
    pip:
      packages: [dask, distributed]
  debian:
    pip:
      packages: [dask, distributed]
python3-pyarrow-pip:
  ubuntu:
    pip:
      packages: [pyarrow]
  debian:
    pip:
      packages: [pyarrow]
