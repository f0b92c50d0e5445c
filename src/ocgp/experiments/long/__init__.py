"""The long MuJoCo stream: thousands of steps of a scripted pusher, scored prequentially."""
