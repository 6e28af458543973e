# @package _global_
# Issue 27's reference: the paper's method as it is, every head-start option off.
