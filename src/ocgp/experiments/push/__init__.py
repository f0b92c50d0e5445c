"""The push-to-pose task: config, scene, episode (own table or external world), sweeps."""
