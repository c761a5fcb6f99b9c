# expect: 5:3: duplicate key 'name' (first at line 4)
root:
  type: Success
  name: A
  name: B
