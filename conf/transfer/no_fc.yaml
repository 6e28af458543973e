# Transfer conv1-3 and fc1 only; fc2 and fc3 start freshly initialised.
name: no_fc
mode: no_fc
