description: Person in front raises an empty open hand; nothing must be grasped.
object: none
human: {side: front, mode: empty, motion: still}
time_limit: 15.0
