; expect: 6:16 unsupported: preferences
(define (problem b1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a))
  (:goal (and (preference p1 (on a b)))))
