"""The PUMA560: its MultibodyPlant, its data files and its defaults."""
