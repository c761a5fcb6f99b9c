# expect: 4:3: unknown node key 'childs' (did you mean 'child'?)
root:
  type: inverter
  childs: {type: Success}
  child: {type: Failure}
