"""``python -m lunarlab``: the ``lunarlab`` command line."""

from lunarlab._cli import main

main()
