"""Course tooling: the exercise generator, the student release, tournaments of a team."""
