"""The ``wigwag`` command (being split into one module per command group)."""

from wigwag.cli.program import (
    app,
    build,
    check,
    demo,
    eval_,
    explore,
    list_,
    macro_record,
    macro_run,
    main,
    read_recording,
    record,
    reindex,
    replay,
    run,
    show,
    spot,
    train,
)

__all__ = [
    "app", "build", "check", "demo", "eval_", "explore", "list_", "macro_record", "macro_run", "main",
    "read_recording", "record", "reindex", "replay", "run", "show", "spot", "train",
]  # fmt: skip
