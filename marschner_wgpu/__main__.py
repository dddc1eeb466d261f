"""``python -m marschner_wgpu``: the same as the ``marschner-wgpu`` command."""

from marschner_wgpu.cli import main

raise SystemExit(main())
