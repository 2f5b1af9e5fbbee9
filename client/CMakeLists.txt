# client/: the `gallop` command line.
