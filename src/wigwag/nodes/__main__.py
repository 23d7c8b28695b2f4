"""``python -m wigwag.nodes <stage|launch> ...``: the node commands alone, as ``launch``
starts its nodes (``wigwag node <stage>`` runs the same commands)."""


def _main() -> None:
    # Imported when run, not at the top: cli/ imports nodes/, not the other way round.
    from wigwag.cli.nodes import main

    main()


_main()
