; expect: 5:27 expected an object name, found `?x`
(define (problem b1)
  (:domain blocks)
  (:objects a b)
  (:init (clear a) (clear ?x))
  (:goal (on a b)))
