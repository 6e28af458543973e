"""The asynchronous A3C / A3CTB (+SIL) training loop assembled by ``torchrl_saev.train``."""
