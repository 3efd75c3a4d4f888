; expect: 3:26 unknown requirement `:stripz`
(define (domain blocks)
  (:requirements :typing :stripz)
  (:predicates (clear ?x)))
