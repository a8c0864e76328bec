#!/bin/sh
# self_contained.sh SOURCE_DIR: fails when a tracked file points outside the repository at the
# folder that development machines keep beside the checkout (a user's clone has none). The
# fixtures' own READMEs (tests/fixtures/**/README.md) may say where the files came from.
# The pattern is split so that this file does not match itself.
cd "$1" || exit 1
if ! git rev-parse --is-inside-work-tree >/dev/null 2>&1; then
  echo "self_contained: $1 is not a git checkout, nothing to list"
  [ "${CI:-}" = true ] && exit 1  # CI always runs in a clone
  exit 77
fi
pattern='\.\./shar''ed|/work/shar''ed|TEXTURE_SHAR''ED_DIR'
if git grep -n -I -E "$pattern" -- . ':(exclude,glob)tests/fixtures/**/README.md'; then
  echo "self_contained: the files above refer to a folder outside the repository"
  exit 1
fi
echo "self_contained: no tracked file refers outside the repository"
