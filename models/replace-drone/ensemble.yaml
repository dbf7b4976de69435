learner: drone_0
combine: mean
members: [member-1, member-2, member-3]
