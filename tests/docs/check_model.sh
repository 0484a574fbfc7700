#!/usr/bin/env bash
# docs/MODEL.md is the repository's copy of the shared design page design/MODEL.md (the
# checked equations, the paper's corrected misprints): below its 4-line header it must be
# the page byte for byte, so the copy cannot drift from the page it copies. Exits 77
# (skipped) where the shared pages are not beside the checkout.
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
page="$root/../shared/design/MODEL.md"
[ -f "$page" ] || { echo "no $page: skipped"; exit 77; }
if ! tail -n +5 "$root/docs/MODEL.md" | cmp -s - "$page"; then
	echo "docs/MODEL.md (from line 5) differs from $page:" >&2
	tail -n +5 "$root/docs/MODEL.md" | diff - "$page" | head -40 >&2
	echo "copy the page again: { head -n 4 docs/MODEL.md; cat $page; } > new && mv new docs/MODEL.md" >&2
	exit 1
fi
echo "docs/MODEL.md equals $page below its header"
