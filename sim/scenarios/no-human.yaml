description: Nobody there; the spam can lies on the desk. The arm must not move.
object: spam
human: {present: false}
time_limit: 15.0
