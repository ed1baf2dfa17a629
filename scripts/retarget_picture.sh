#!/bin/sh
# Makes docs/images/retarget.png: RobotExpressive's Walking (left) retargeted onto
# CesiumMan, the soldier and the built-in demo, each drawn by `sinew render` at 0.3 s.
# Run from the repository root, with ../shared/data present.
set -e
D=../shared/data
T=$(mktemp -d)
sinew() { cargo run -q --release -- "$@"; }
R=$D/gltf/RobotExpressive/RobotExpressive.glb
sinew retarget $R $D/gltf/CesiumMan/CesiumMan.glb $T/man.glb --clip Walking
sinew retarget $R $D/soldier/soldier.m3d $T/soldier.m3d --clip Walking --map docs/maps/robot_to_soldier.json
sinew retarget $R demo $T/demo.glb --clip Walking
sinew render $R --clip Walking --time 0.3 --size 300x300 --out $T/0.png
for m in man.glb soldier.m3d demo.glb; do
    sinew render $T/$m --time 0.3 --size 300x300 --out $T/$m.png --textures $D/soldier
done
python3 scripts/side_by_side.py docs/images/retarget.png $T/0.png $T/man.glb.png $T/soldier.m3d.png $T/demo.glb.png
rm -r "$T"
