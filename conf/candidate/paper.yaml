# @package _global_
# The reference: the paper's method as it is, every head-start option off.
