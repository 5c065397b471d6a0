# buf configuration for the rotsync API (buf from npm: see package.json).
# released/ holds the protos of past releases, for `buf breaking`; they are
# not part of the module.
version: v2
modules:
  - path: .
    excludes:
      - released
lint:
  use:
    - STANDARD
breaking:
  use:
    - FILE
