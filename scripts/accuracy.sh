#!/usr/bin/env bash
# The pose accuracy table, end to end as a user runs the mirror: avatar-mirror on each clip
# or scenario (pace=consumer, so the run is repeatable), then avatar-tool eval against its
# truth, relative (first frames aligned) and absolute. Prints one row per clip with each
# target and whether it is met. Needs the release build (scripts/build.sh release).
#   scripts/accuracy.sh [--eigenfaces FILE] [--variants] [BUILD_DIR]  (default build/release)
# --eigenfaces: the pose table with another eigenface basis in place of the shipped one
# (tests/data/held_out: the basis trained without the independent clips' people, whose table
# is the test figure for those clips); the detection and landmark rows, which the vision
# suite measures with the shipped assets, are then left out.
# --variants: also the independent clips mirrored, grey (chroma removed, as a mono camera
# gives) and both, made here with ffmpeg (the truth mirrored with them): seven more clips of
# the same faces, so that a change is judged on ten, not three.
set -euo pipefail
cd "$(dirname "$0")/.."
eigenfaces="" variants=0
while [ $# -gt 0 ]; do
  case "$1" in
    --eigenfaces)
      eigenfaces="${2:?accuracy: --eigenfaces needs a file}"
      shift 2
      [ -f "$eigenfaces" ] || { echo "accuracy: $eigenfaces: no such file" >&2; exit 1; } ;;
    --variants) variants=1; shift ;;
    *) break ;;
  esac
done
build="${1:-build/release}"
mirror="$build/app/avatar-mirror" tool="$build/tools/avatar-tool"
for exe in "$mirror" "$tool"; do
  [ -x "$exe" ] || { echo "accuracy: $exe is missing: run scripts/build.sh release first" >&2; exit 1; }
done
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

# Every run's configuration: the clips' camera (their focal length) or the host's without a
# display and button, with the assets folder when another basis is asked for.
clip_toml="$out/clip.toml" plain_toml="$out/plain.toml"
cp tests/data/independent_clips/clip.toml "$clip_toml"
printf '[display]\nuri = "none"\n\n[button]\nuri = "none"\n' > "$plain_toml"
if [ -n "$eigenfaces" ]; then
  mkdir "$out/assets"
  for f in assets/*; do ln -s "$PWD/$f" "$out/assets/"; done
  rm "$out/assets/eigenfaces.bin"
  cp "$eigenfaces" "$out/assets/eigenfaces.bin"
  printf '\n[assets]\ndir = "%s"\n' "$out/assets" | tee -a "$clip_toml" >> "$plain_toml"
fi

fig() { awk -v k="$1" '$1 == k { print $2 }' "$2"; }
# met VALUE BOUND: "yes" when VALUE <= BOUND.
met() { awk -v v="$1" -v b="$2" 'BEGIN { print (v <= b) ? "yes" : "NO" }'; }

printf '%-22s %-9s %6s %6s %6s %6s %7s %6s  %s\n' clip mode yaw pitch roll max tracked first "met (<= target deg per angle, share >= target)"
row() {  # name track.csv truth.csv relative-target-deg target-share [absolute-target-deg]
  local name="$1" csv="$2" truth="$3" deg="$4" share="$5" first modes=relative
  [ -n "${6:-}" ] && modes="relative absolute"
  first=$(awk -F, 'NR > 1 && $3 == "TRACK" { print $1; exit }' "$csv")
  for mode in $modes; do
    local flag=""
    [ "$mode" = absolute ] && flag=--absolute
    [ "$mode" = absolute ] && deg="$6"
    if ! "$tool" eval "$csv" "$truth" $flag > "$out/eval.txt" 2> "$out/eval.err"; then
      printf '%-22s %-9s %s\n' "$name" "$mode" "$(cat "$out/eval.err")"
      continue
    fi
    local y p r s m ok
    y=$(fig yaw_mae_deg "$out/eval.txt") p=$(fig pitch_mae_deg "$out/eval.txt")
    r=$(fig roll_mae_deg "$out/eval.txt") s=$(fig track_share "$out/eval.txt")
    m=$(printf '%s\n' "$y" "$p" "$r" | sort -g | tail -1)
    ok="$(met "$m" "$deg")"
    [ "$(awk -v s="$s" -v t="$share" 'BEGIN { print (s >= t) }')" = 1 ] || ok="NO (tracked)"
    printf '%-22s %-9s %6.2f %6.2f %6.2f %6.2f %7.3f %6s  %s\n' "$name" "$mode" "$y" "$p" "$r" "$m" "$s" "${first:--}" "$ok"
  done
}

# Independent clips (another renderer; targets of the unseen-faces issue: 2 deg relative,
# 3 absolute, 97 % tracked, 90 % for the grey one).
for clip in salley savage shimkus_grey; do
  share=0.97
  [ "$clip" = shimkus_grey ] && share=0.90
  "$mirror" --config "$clip_toml" \
    --camera "file:tests/data/independent_clips/$clip.mp4?pace=consumer" \
    --track-csv "$out/$clip.csv" > /dev/null 2>&1 || echo "accuracy: avatar-mirror failed on $clip" >&2
  row "$clip" "$out/$clip.csv" "tests/data/independent_clips/${clip}_truth.csv" 2.0 "$share" 3.0
done
# The same clips mirrored (yaw, roll and x negated in the truth; its feature points left
# out), grey, and mirrored and grey; shimkus_grey is grey already.
if [ "$variants" = 1 ]; then
  for clip in salley savage shimkus_grey; do
    for v in mirrored grey mirrored_grey; do
      [ "$clip" = shimkus_grey ] && [ "$v" != mirrored ] && continue
      case "$v" in
        mirrored) vf=hflip ;;
        grey) vf="format=gray,format=yuv420p" ;;
        mirrored_grey) vf="hflip,format=gray,format=yuv420p" ;;
      esac
      name="${clip}_$v" truth="tests/data/independent_clips/${clip}_truth.csv"
      ffmpeg -loglevel error -y -i "tests/data/independent_clips/$clip.mp4" -vf "$vf" \
        -c:v libx264 -crf 20 -pix_fmt yuv420p "$out/$name.mp4"
      if [ "$v" = grey ]; then
        cp "$truth" "$out/${name}_truth.csv"
      else
        awk -F, -v OFS=, 'NR == 1 { print; next } { $4 = -$4; $6 = -$6; $7 = -$7; for (i = 10; i <= NF; ++i) $i = ""; print }' \
          "$truth" > "$out/${name}_truth.csv"
      fi
      share=0.97
      [ "$clip" = shimkus_grey ] && share=0.90
      "$mirror" --config "$clip_toml" --camera "file:$out/$name.mp4?pace=consumer" \
        --track-csv "$out/$name.csv" > /dev/null 2>&1 || echo "accuracy: avatar-mirror failed on $name" >&2
      row "$name" "$out/$name.csv" "$out/${name}_truth.csv" 2.0 "$share" 3.0
    done
  done
fi
# The project's synthetic scenarios (its own renderer; 1.5 deg relative per angle). Relative
# only: the synthetic head's mesh is warped onto a photo of a turned face, so its truth frame
# is not the frame the face appears to look in.
for s in slow_turns yaw30 fast_turns nods lighting expressions turns_60s; do
  "$mirror" --config "$plain_toml" --camera "synthetic:tests/data/synthetic/$s.toml?pace=consumer" \
    --track-csv "$out/$s.csv" --truth-csv "$out/$s.truth.csv" > /dev/null 2>&1 ||
    echo "accuracy: avatar-mirror failed on $s" >&2
  row "synthetic:$s" "$out/$s.csv" "$out/$s.truth.csv" 1.5 0.97
done

# The pose must not depend on the frame rate: each clip fed at half its rate (skip=1, every
# other frame) against its full-rate track at the same frames, absolute (2 deg per angle).
# The real BU clip has no truth; this is the one figure it has a target for on its own.
"$mirror" --config "$plain_toml" --camera "file:tests/data/bu_ssm9/ssm9.mpg?pace=consumer" \
  --track-csv "$out/bu.csv" > /dev/null 2>&1 || echo "accuracy: avatar-mirror failed on bu" >&2
for clip in salley savage bu; do
  if [ "$clip" = bu ]; then
    uri="file:tests/data/bu_ssm9/ssm9.mpg" args=(--config "$plain_toml")
  else
    uri="file:tests/data/independent_clips/$clip.mp4" args=(--config "$clip_toml")
  fi
  "$mirror" "${args[@]}" --camera "$uri?pace=consumer&skip=1" --track-csv "$out/$clip.half.csv" \
    > /dev/null 2>&1 || echo "accuracy: avatar-mirror failed on $clip at half rate" >&2
  awk -F, -v OFS=, 'NR == 1 { print; next } $1 % 2 == 0 { $1 = $1 / 2; print }' "$out/$clip.csv" \
    > "$out/$clip.full-even.csv"
  row "$clip half vs full rate" "$out/$clip.half.csv" "$out/$clip.full-even.csv" 2.0 0.97 2.0
done

if [ -n "$eigenfaces" ]; then
  echo
  echo "(eigenfaces $eigenfaces: the BU landmark, skin, detection and landmark rows use the shipped assets and are left out)"
  exit 0
fi

# Detection and landmarks on the labelled photos (tests/data/faces: 7 images, 20 faces, 7 of
# them at least 60 px wide), from the vision suite's own measurements. Which figure is which:
# the leave-one-image-out rows never saw the image they are scored on (the skin table, or the
# landmark cascade, trained on the other six); the shipped-asset rows are scored on the
# photos the skin table and the cascade were trained on, so they are development figures.
# Targets (unseen-faces issue): recall >= 0.95 on faces >= 60 px at IoU >= 0.5 with no more
# false detections than OpenCV's cascade on the same images, >= 0.90 on grey copies.
# The real BU clip has no truth: its tracker pose against the landmark pose of every frame,
# ours and dlib's (target 5 deg MAE per angle), and the two landmark poses against each other.
if [ -x "$build/tests/test_integration" ]; then
  echo
  "$build/tests/test_integration" --gtest_filter='TrackerOnTheBuClip.PoseAgreesWithTheLandmarkPose' 2>&1 |
    awk '/^BU clip, / {
      print
      if ($0 !~ /^BU clip, tracker against/) next
      m = 0
      for (i = 1; i <= NF; ++i) if ($i == "yaw" || $i == "pitch" || $i == "roll") { v = $(i + 1) + 0; if (v > m) m = v }
      print "  target 5 deg MAE per angle: " (m <= 5 ? "yes" : "NO") }'
fi
# Skin from dark to pale: the share of each labelled face's skin the skin table takes for skin,
# by skin tone (ITA), with the detector's gate and threshold.
if [ -x "$build/tests/test_integration" ]; then
  echo
  "$build/tests/test_integration" --gtest_filter='SkinTones.DarkToPaleFacesAreSkin' 2>&1 |
    awk '/^face .*ITA/ { on = 1 } on && !/^\[/ { print } /^worst share/ { on = 0 }'
fi
vision="$build/tests/test_vision"
if [ -x "$vision" ]; then
  "$vision" --gtest_filter='FaceDetect.LeaveOneImageOutSkinTable:FaceDetect.ShippedAssetsOnAnnotatedPhotos:FaceDetect.GreyCopiesOfThePhotos:FaceDetect.ComparedWithTheOpenCvCascade:Landmarks.LeaveOneImageOutFromPerturbedAndDetectorBoxes' \
    > "$out/vision.txt" 2>&1 || echo "accuracy: a vision measurement failed its bound (see below)" >&2
  echo
  printf '%-44s %9s %9s %8s  %s\n' detector "recall" ">=60 px" "false" "met (>=60 px recall >= target, false <= OpenCV's)"
  haar_false=$(awk '/^\[OpenCV Haar cascade\] recall/ { for (i = 1; i <= NF; ++i) if ($i == "detections") print $(i + 1) }' "$out/vision.txt")
  awk -v hf="${haar_false:-0}" '
    /^\[[^]]*\] recall [0-9]+\/[0-9]+ = / {
      name = substr($0, 2, index($0, "]") - 2)
      match($0, /recall [0-9]+\/[0-9]+/); all = substr($0, RSTART + 7, RLENGTH - 7)
      match($0, />= 60 px: [0-9]+\/[0-9]+ = [0-9.]+/); s = substr($0, RSTART, RLENGTH); split(s, a, " ")
      big = a[4]; r60 = a[6]
      match($0, /false detections [0-9]+/); f = substr($0, RSTART + 17, RLENGTH - 17)
      target = (name ~ /grey/) ? 0.90 : 0.95
      if (name == "ours") next  # the shipped row again, beside the peer
      if (name ~ /Haar/) ok = "(the peer)"
      else ok = (r60 + 0 >= target && (name ~ /grey/ || f + 0 <= hf + 0)) ? "yes" : "NO"
      printf "%-44s %9s %9s %8s  %s\n", name, all, big, f, ok
    }' "$out/vision.txt"
  echo
  printf '%-48s %6s %6s %9s  %s\n' landmarks "fits" "NME" "features" "(NME: mean point error over the eye distance, all 68 and the 17 feature points)"
  awk '/^leave-one-image-out, perturbed landmark boxes|^\(mean shape in the same boxes\)/ {
      name = $0; sub(/ +[0-9]+ fits.*/, "", name)
      match($0, /[0-9]+ fits/); n = substr($0, RSTART, RLENGTH - 5)
      match($0, /all [0-9.]+/); all = substr($0, RSTART + 4, RLENGTH - 4)
      match($0, /features [0-9.]+/); feat = substr($0, RSTART + 9, RLENGTH - 9)
      printf "%-48s %6s %6s %9s\n", name, n, all, feat
    }
    /^fits with NME < 0.12:/ { print "from the detector'"'"'s boxes (leave one image out): " $0 }
    /^detector found/ { print "from the detector'"'"'s boxes: " $0 }' "$out/vision.txt"
else
  echo "accuracy: $vision is missing: the detection and landmark rows are left out" >&2
fi
