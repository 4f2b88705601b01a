#!/bin/bash
# usage: rundiag.sh OUTNAME [env assignments...]
cd /work/wt-c3why
S=${SPOOL:-/tmp/p8render5/case3_two_people_taking_turns}; D=/tmp/c3why/diag_$1; shift
rm -rf $D; mkdir -p $D/cam1 $D/cam3
env PANOHEAD_DIAG_DIR=$D "$@" nice ${VPC:-build/c3why/vision_pc/vision_pc} detect --calib calib/default_rig.yaml --cam1 $S/cam1 --cam3 $S/cam3 --joint-states $S/joint_states.csv --out $D/out.jsonl 2>&1 | tail -1
