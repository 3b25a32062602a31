"""``python -m jaxrotor.cli``: the ``jaxrotor`` command."""

from jaxrotor.cli import console

if __name__ == "__main__":
    console()
