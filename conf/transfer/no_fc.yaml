# Transfer conv1-3 and fc1 only; fc2 and fc3 start freshly initialised.
defaults:
  - _base
  - _self_

name: no_fc
mode: no_fc
normalize_fc2: auto       # rescale a transferred fc2 (weight / max|weight|, bias / max|bias|) as the
                          # authors' code did: auto = when the value head was not pre-trained ([SL]);
                          # true | false force it on or off
