# For the pre-commit framework (https://pre-commit.com): in a repository's
# .pre-commit-config.yaml,
#   - repo: <this repository's URL>
#     rev: <a tag or commit>
#     hooks:
#       - id: btltl-check
# `language: rust` has pre-commit build btltl with cargo; the check runs on the
# btltl.toml found from the repository's top level (pre-commit stashes unstaged
# changes first, so what is checked is what is committed).
- id: btltl-check
  name: btltl check
  description: Verify behavior trees against their LTL specifications (btltl.toml).
  entry: btltl check --quiet
  language: rust
  pass_filenames: false
  files: \.(xml|toml)$
