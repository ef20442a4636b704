"""The outputs layer: analysis reports, grasp files, the command line, HTML snapshots."""
