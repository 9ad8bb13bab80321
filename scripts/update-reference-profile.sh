#!/usr/bin/env bash
# Regenerates profiles/reference.json and docs/profile.md from the parser's key table (a test fails
# when they are stale). Run after adding or changing a profile key, and review the diff.
set -euo pipefail
cd "$(dirname "$0")/.."
exe="${PROMANIM:-build/src/promanim}"
"$exe" reference-profile > profiles/reference.json
{
  echo "# Profile reference"
  echo
  echo "Every key of a promanim profile, generated from the parser's own key table by"
  echo "\`scripts/update-reference-profile.sh\` (a test checks this file matches the code). Keys starting"
  echo "with \`\$\` are comments and may appear anywhere. Unknown keys, wrong types and out-of-range values are"
  echo "errors naming the JSON path (\`controllers.jaw.max\`). \`profiles/reference.json\` lists the same keys"
  echo "with their defaults as a profile you can copy."
  echo
  echo "A *controller* (section 3 of the paper: a controller and its variable, with min/max bounds) is"
  echo "\`null\` (not driven), \`{\"morph\": \"jawOpen\", \"min\": 0, \"max\": 1}\` (every mesh with that morph"
  echo "target; weights), or \`{\"node\": \"Jaw\", \"channel\": \"rotation\", \"axis\": [1, 0, 0], \"min\": 0, \"max\": 15}\`"
  echo "(degrees about the node's local axis, composed after its rest rotation; or \`\"translation\"\` in rig"
  echo "units along the axis in the node's rest frame). The scheduler computes a value 0..1 that is mapped"
  echo "linearly onto [min, max]."
  echo
  echo "Wherever a profile names a node (a controller's \`node\`, \`gestures.*.nodes\`, \`gaze.eyes\`,"
  echo "\`gaze.head_node\`, \`gaze.points[].node\`, \`gestures.procedural_head.node\`), \`\"#12\"\` (a \`#\` and"
  echo "only digits) is node 12 of the glTF \`nodes\` array: for nodes whose name is missing or repeated"
  echo "(RobotExpressive's second \`Torso\`). An index outside the rig is an error naming the JSON path."
  echo
  "$exe" reference-profile --markdown
} > docs/profile.md
echo "updated profiles/reference.json and docs/profile.md"
