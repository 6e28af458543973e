# Transfer conv1-3, fc1, fc2 and fc3 (fc3 only when the value head was pre-trained).
defaults:
  - _base
  - _self_

name: all
mode: all
normalize_fc2: auto       # rescale a transferred fc2 (weight / max|weight|, bias / max|bias|) as the
                          # authors' code did: auto = when the value head was not pre-trained ([SL]);
                          # true | false force it on or off
