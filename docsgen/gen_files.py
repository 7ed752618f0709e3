"""The mkdocs-gen-files script (``mkdocs.yml``): writes the env pages, the sweeps page and the
API reference into the build, never into the checkout, so they cannot go stale."""

from __future__ import annotations

import sys
from pathlib import Path

import mkdocs_gen_files

# mkdocs-gen-files runs this file by path: make ``docsgen`` and ``ucpr_gym`` of this checkout
# importable (not an installed copy).
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import ucpr_gym  # noqa: E402
from docsgen.api_pages import api_pages  # noqa: E402
from docsgen.env_pages import env_page, env_page_path  # noqa: E402
from docsgen.sweep_pages import PAGE as SWEEPS_PAGE  # noqa: E402
from docsgen.sweep_pages import sweep_page  # noqa: E402

for env_id in ucpr_gym.ENV_IDS:
    with mkdocs_gen_files.open(env_page_path(env_id), "w") as page:
        page.write(env_page(env_id))
with mkdocs_gen_files.open(SWEEPS_PAGE, "w") as page:
    page.write(sweep_page())
for api in api_pages():
    with mkdocs_gen_files.open(api.path, "w") as page:
        page.write(api.markdown())
