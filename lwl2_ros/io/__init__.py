"""Files: BVH, DeepMimic clips, rosbag2 bags, dataset and model-artifact stores. Imports core."""
