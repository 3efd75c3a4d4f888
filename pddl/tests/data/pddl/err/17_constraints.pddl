; expect: 7:4 unsupported: constraints
(define (problem b1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a))
  (:goal (on a b))
  (:constraints (always (clear a))))
