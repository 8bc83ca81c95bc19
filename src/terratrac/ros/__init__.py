"""ROS 2 faces of terratrac: the live node and the bag replay (the ``ros`` extra)."""
