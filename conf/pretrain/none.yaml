# No pre-training: the A3C network starts from its fresh initialisation.
name: none
label: null
supervised: false
value: false
reconstruction: false
