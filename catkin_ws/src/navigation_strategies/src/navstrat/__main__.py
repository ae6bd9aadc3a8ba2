"""``python -m navstrat``: the ``navstrat`` command (:mod:`navigation_strategies.cli.navstrat`)."""

from navigation_strategies.cli.navstrat import main

if __name__ == '__main__':
    main()
