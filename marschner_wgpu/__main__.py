"""``python -m marschner_wgpu``: the same as the ``marschner-wgpu`` command."""

from .cli import main

raise SystemExit(main())
