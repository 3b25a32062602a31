"""``python -m jaxrotor.cli``: the ``jaxrotor`` command."""

from . import console

if __name__ == "__main__":
    console()
