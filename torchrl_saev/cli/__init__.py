"""What the commands (``python -m torchrl_saev.<command>``) share below their modules:
the error boundary (``errors``), the cluster launchers (``launchers``) and the reading of
any checkpoint's network for ``play``, ``inspect`` and the results page
(``checkpoint_network``)."""
