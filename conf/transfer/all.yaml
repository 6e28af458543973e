# Transfer conv1-3, fc1, fc2 and fc3 (fc3 only when the value head was pre-trained).
name: all
mode: all
