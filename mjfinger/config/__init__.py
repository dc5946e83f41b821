"""What a run is: an experiment (built-in name, experiment file or trajectory) read and
checked into parameters and a trajectory."""
