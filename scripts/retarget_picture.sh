#!/bin/sh
# Makes docs/images/retarget.png: a CMU motion-capture walk (cmu_131_02.bvh, its skeleton
# on the left) retargeted with no bone map onto CesiumMan, RobotExpressive and the soldier,
# each drawn by `sinew render` at the same time, feet on the floor.
# Run from the repository root, with ../shared/data present; SINEW overrides the binary.
set -e
D=../shared/data
T=$(mktemp -d)
sinew() { ${SINEW:-cargo run -q --release --} "$@"; }
S=$D/bvh/cmu_131_02.bvh
AT=4.0
sinew retarget $S $D/gltf/CesiumMan/CesiumMan.glb $T/man.glb
sinew retarget $S $D/gltf/RobotExpressive/RobotExpressive.glb $T/robot.glb
sinew retarget $S $D/soldier/soldier.m3d $T/soldier.m3d
sinew render $S --time $AT --size 300x300 --out $T/0.png --skeleton
for m in man.glb robot.glb soldier.m3d; do
    sinew render $T/$m --time $AT --size 300x300 --out $T/$m.png --textures $D/soldier
done
python3 scripts/side_by_side.py docs/images/retarget.png $T/0.png $T/man.glb.png $T/robot.glb.png $T/soldier.m3d.png
rm -r "$T"
