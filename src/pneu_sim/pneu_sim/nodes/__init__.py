"""What the master and slave nodes share: parameters, topics, the period's work (rclpy through pneu_msgs_py's
middleware).
"""
