"""``python -m dftseq``: the same command line as the ``dftseq`` script."""

from dftseq.cli.main import main

if __name__ == "__main__":
    main()
