"""The Hydra configs, installed as the package ``torchrl_saev.conf``.

This folder stays at the top of the repository and is the one copy: ``pyproject.toml``
maps it into the package (``package-dir``), so a wheel, an sdist and an editable
install all read these files.
"""
