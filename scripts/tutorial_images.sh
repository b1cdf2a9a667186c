#!/usr/bin/env bash
# Makes the pictures of docs/tutorial.md in docs/img/ with the commands the tutorial shows.
# Every figure registered in gridweave.figures.FIGURES whose picture is missing is made (all of
# them with FORCE=1), at quick sizes unless FULL=1.
set -euo pipefail
cd "$(dirname "$0")/.."
img=docs/img
mkdir -p "$img"
quick=--quick
[ "${FULL:-0}" = 1 ] && quick=
have() { compgen -G "$img/fig$1.png" > /dev/null || compgen -G "$img/fig$1_*.png" > /dev/null; }
for fig in $(python -c 'from gridweave.figures import FIGURES; print(" ".join(FIGURES))'); do
    if [ "${FORCE:-0}" != 1 ] && have "$fig"; then
        continue
    fi
    gridweave figure "$fig" --out "$img" $quick --quiet
done
tmp=$(mktemp -d)
gridweave pattern fpo -n 1024 --seed 1 -o "$tmp/fpo.txt"
gridweave analyze "$tmp/fpo.txt" --spectrum "$img/fpo-spectrum.png" > /dev/null
gridweave layout --pattern blue-noise -n 16 --tile 2 --size 8x8 --plot "$img/layout.png" > /dev/null
rm -rf "$tmp"
chmod 644 "$img"/*
echo "pictures in $img/"
