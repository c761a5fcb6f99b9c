# expect: 5:3: parallel 'Watch' needs at least one child, has 0
root:
  type: parallel
  name: Watch
  children: []
