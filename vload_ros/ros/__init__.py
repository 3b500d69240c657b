"""Thin ROS layer: message conversion and parameter declaration helpers."""
