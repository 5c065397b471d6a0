# buf configuration for the rotsync API (buf from npm: see package.json).
version: v2
lint:
  use:
    - STANDARD
breaking:
  use:
    - FILE
