; expect: 6:1 missing `(:goal ...)` in problem
(define (problem b1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a))
)
