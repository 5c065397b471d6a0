# rotsync.v1 as released in v1.0.0 (git tag v1.0.0): what `buf breaking`
# compares proto/ against. Never edit; a new release adds a directory.
version: v2
