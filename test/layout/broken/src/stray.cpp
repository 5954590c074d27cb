// A source outside every subsystem folder: the layout check must reject it.
