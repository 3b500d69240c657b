"""vload_ros: road roughness to moving-vehicle tyre loads."""
