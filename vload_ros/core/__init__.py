"""Numerical core: numpy/scipy only, never imports rclpy."""
