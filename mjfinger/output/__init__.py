"""What a run leaves behind: the results folder, figures, the video, the OpenSim export."""
