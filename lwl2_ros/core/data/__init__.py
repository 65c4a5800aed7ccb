"""Training data and scores: LA-DPP batches, augmentation, the human arm model, metrics and model-folder
manifests."""
